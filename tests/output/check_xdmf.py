#!/usr/bin/python3
"""Checks the XDMF indices written by spoutdem::output (particles.xdmf, droplets.xdmf, gas.xdmf)
against the HDF5 files they reference.

usage: check_xdmf.py [--grids N] XDMF...
Prints "XDMF: ok" or "XDMF: FAIL <the problem>" per file; exit 0 if all are well-formed and
consistent, 1 otherwise; 77 if h5py is missing (Debian: python3-h5py). Checks: XML parses; an XDMF
3 temporal collection; every grid has a Time and attributes; every DataItem is HDF, names an
existing file (relative to the XDMF) and dataset whose shape matches Dimensions and whose type
matches NumberType/Precision; times strictly increase. A Polyvertex grid (particles, droplets) has
an XYZ geometry and node attributes of its element count. A 3DCoRectMesh grid (gas) has node
Dimensions (nz+1, ny+1, nx+1), an ORIGIN_DXDYDZ geometry of two XML DataItems of 3 values (z, y,
x order) with positive spacing, and cell attributes shaped (nz, ny, nx), vectors (nz, ny, nx, 3);
where the file states its grid (root attributes cells = (nx, ny, nz) and spacing_m, origin_m in x,
y, z order) the XDMF must say the same.
"""
import os
import sys
import xml.etree.ElementTree as ET

try:
    import h5py
except ImportError:
    print("h5py missing (apt-get install python3-h5py)")
    sys.exit(77)

KINDS = {"Float": "f", "UInt": "u", "Int": "i", "UChar": "u", "Char": "i"}


class Bad(Exception):
    pass


def fail(msg):
    raise Bad(msg)


def check_item(item, folder, want, where):
    """The DataItem is HDF, Dimensions == want, and its dataset exists with that shape; returns the
    h5py file name and dataset path."""
    if item is None:
        fail(where + ": no DataItem")
    if item.get("Format") != "HDF":
        fail(where + ": Format is not HDF")
    dims = tuple(int(d) for d in item.get("Dimensions", "").split())
    if dims != want:
        fail("%s: Dimensions %s, expected %s" % (where, dims, want))
    text = (item.text or "").strip()
    if ":" not in text:
        fail(where + ": DataItem text is not FILE:/DATASET: " + text)
    file_name, dataset = text.split(":", 1)
    if os.path.isabs(file_name):
        fail(where + ": path is not relative: " + file_name)
    path = os.path.join(folder, file_name)
    if not os.path.isfile(path):
        fail(where + ": missing file " + path)
    with h5py.File(path, "r") as f:
        if dataset not in f:
            fail("%s: %s has no dataset %s" % (where, file_name, dataset))
        d = f[dataset]
        if d.shape != dims:
            fail("%s: %s:%s has shape %s, Dimensions say %s" % (where, file_name, dataset, d.shape, dims))
        kind = KINDS.get(item.get("NumberType", "Float"))
        if d.dtype.kind != kind or d.dtype.itemsize != int(item.get("Precision", "4")):
            fail("%s: %s:%s is %s, DataItem says %s %s" % (where, file_name, dataset, d.dtype,
                                                           item.get("NumberType"), item.get("Precision")))
    return path


def check_polyvertex(grid, name, folder):
    topo = grid.find("Topology")
    rows = int(topo.get("NumberOfElements"))
    geometry = grid.find("Geometry")
    if geometry is None or geometry.get("GeometryType") != "XYZ":
        fail(name + ": no XYZ geometry")
    check_item(geometry.find("DataItem"), folder, (rows, 3), name + "/Geometry")
    attributes = grid.findall("Attribute")
    if not attributes:
        fail(name + ": no attributes")
    for a in attributes:
        columns = {"Vector": 3, "Scalar": 1}.get(a.get("AttributeType"))
        if columns is None:
            fail(name + ": attribute type " + str(a.get("AttributeType")))
        if a.get("Center", "Node") != "Node":
            fail("%s/%s: Center is %s, not Node" % (name, a.get("Name", "?"), a.get("Center")))
        want = (rows,) if columns == 1 else (rows, columns)
        check_item(a.find("DataItem"), folder, want, name + "/" + a.get("Name", "?"))


def xml_values(item, where):
    if item is None or item.get("Format") != "XML" or item.get("Dimensions") != "3":
        fail(where + ": not an XML DataItem of Dimensions 3")
    values = [float(v) for v in (item.text or "").split()]
    if len(values) != 3:
        fail("%s: %d values, expected 3" % (where, len(values)))
    return values


def check_corect(grid, name, folder):
    topo = grid.find("Topology")
    nodes = tuple(int(d) for d in topo.get("Dimensions", "").split())
    if len(nodes) != 3 or min(nodes) < 2:
        fail("%s: 3DCoRectMesh Dimensions %s are not 3 node counts of at least 2" % (name, nodes))
    cells = tuple(n - 1 for n in nodes)  # (nz, ny, nx)
    geometry = grid.find("Geometry")
    if geometry is None or geometry.get("GeometryType") != "ORIGIN_DXDYDZ":
        fail(name + ": no ORIGIN_DXDYDZ geometry")
    items = geometry.findall("DataItem")
    if len(items) != 2:
        fail(name + ": ORIGIN_DXDYDZ needs two DataItems (origin, spacing)")
    origin = xml_values(items[0], name + "/Geometry origin")
    spacing = xml_values(items[1], name + "/Geometry spacing")
    if not all(h > 0 for h in spacing):
        fail("%s: spacing %s is not positive" % (name, spacing))
    attributes = grid.findall("Attribute")
    if not attributes:
        fail(name + ": no attributes")
    for a in attributes:
        where = name + "/" + a.get("Name", "?")
        kind = a.get("AttributeType")
        if kind not in ("Scalar", "Vector"):
            fail(where + ": attribute type " + str(kind))
        if a.get("Center") != "Cell":
            fail("%s: Center is %s, not Cell" % (where, a.get("Center")))
        want = cells if kind == "Scalar" else cells + (3,)
        path = check_item(a.find("DataItem"), folder, want, where)
        with h5py.File(path, "r") as f:
            if "cells" in f.attrs and tuple(int(c) for c in f.attrs["cells"])[::-1] != cells:
                fail("%s: the file says cells (nx, ny, nz) = %s, the XDMF %s" %
                     (where, tuple(f.attrs["cells"]), cells[::-1]))
            for key, stated in (("spacing_m", spacing), ("origin_m", origin)):
                if key in f.attrs and [float(v) for v in f.attrs[key]][::-1] != stated:
                    fail("%s: the file says %s (x, y, z) = %s, the XDMF (z, y, x) %s" %
                         (where, key, list(f.attrs[key]), stated))


def check(xdmf, want_grids):
    try:
        root = ET.parse(xdmf).getroot()
    except ET.ParseError as e:
        fail("not well-formed XML: %s" % e)
    if root.tag != "Xdmf" or root.get("Version") != "3.0":
        fail("root is not <Xdmf Version=\"3.0\">")
    collection = root.find("Domain/Grid")
    if collection is None or collection.get("GridType") != "Collection" or \
            collection.get("CollectionType") != "Temporal":
        fail("no temporal collection under Domain")
    grids = collection.findall("Grid")
    if want_grids is not None and len(grids) != want_grids:
        fail("%d grids, expected %d" % (len(grids), want_grids))
    folder = os.path.dirname(os.path.abspath(xdmf))
    last_time = None
    for grid in grids:
        name = grid.get("Name", "?")
        time = grid.find("Time")
        if time is None:
            fail(name + ": no Time")
        t = float(time.get("Value"))
        if last_time is not None and not t > last_time:
            fail("%s: time %r does not increase (previous %r)" % (name, t, last_time))
        last_time = t
        topo = grid.find("Topology")
        kind = topo.get("TopologyType") if topo is not None else None
        if kind == "Polyvertex":
            check_polyvertex(grid, name, folder)
        elif kind == "3DCoRectMesh":
            check_corect(grid, name, folder)
        else:
            fail(name + ": topology is neither Polyvertex nor 3DCoRectMesh")
    return len(grids)


def main():
    args = sys.argv[1:]
    want_grids = None
    if len(args) >= 2 and args[0] == "--grids":
        want_grids = int(args[1])
        args = args[2:]
    if not args:
        print(__doc__)
        return 1
    status = 0
    for xdmf in args:
        try:
            print("%s: ok, %d grids" % (xdmf, check(xdmf, want_grids)))
        except (Bad, OSError, ValueError) as e:
            print("%s: FAIL %s" % (xdmf, e))
            status = 1
    return status


sys.exit(main())
