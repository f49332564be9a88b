#!/usr/bin/python3
"""Checks a particles.xdmf written by spoutdem::output against the HDF5 files it references.

usage: check_xdmf.py [--grids N] XDMF...
Prints "XDMF: ok" or "XDMF: FAIL <the problem>" per file; exit 0 if all are well-formed and
consistent, 1 otherwise; 77 if h5py is missing (Debian: python3-h5py). Checks: XML parses; an XDMF 3 temporal collection; every grid is a
Polyvertex with a Time, XYZ geometry and attributes; every DataItem is HDF, names an existing file
(relative to the XDMF) and dataset whose shape matches Dimensions and whose type matches
NumberType/Precision; element counts agree within a grid; times strictly increase.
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


def check_item(item, folder, rows, columns, where):
    if item is None:
        fail(where + ": no DataItem")
    if item.get("Format") != "HDF":
        fail(where + ": Format is not HDF")
    dims = tuple(int(d) for d in item.get("Dimensions", "").split())
    want = (rows,) if columns == 1 else (rows, columns)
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
        if topo is None or topo.get("TopologyType") != "Polyvertex":
            fail(name + ": topology is not Polyvertex")
        rows = int(topo.get("NumberOfElements"))
        geometry = grid.find("Geometry")
        if geometry is None or geometry.get("GeometryType") != "XYZ":
            fail(name + ": no XYZ geometry")
        check_item(geometry.find("DataItem"), folder, rows, 3, name + "/Geometry")
        attributes = grid.findall("Attribute")
        if not attributes:
            fail(name + ": no attributes")
        for a in attributes:
            columns = {"Vector": 3, "Scalar": 1}.get(a.get("AttributeType"))
            if columns is None:
                fail(name + ": attribute type " + str(a.get("AttributeType")))
            check_item(a.find("DataItem"), folder, rows, columns, name + "/" + a.get("Name", "?"))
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
