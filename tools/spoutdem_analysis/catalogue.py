"""ROOT/catalog.sqlite, read-only, in one read transaction."""
import os
import sqlite3


class Catalogue:
    """The catalogue of one root, opened read-only (URI mode=ro) once: every query of the tool
    runs in one read transaction, so the numbers of a running job are those of one consistent
    moment (the catalogue is in WAL mode: a reader does not hold up the job's writes). The SQL
    given is run as it is, so that a report can quote the exact text."""

    def __init__(self, root):
        path = os.path.join(root, "catalog.sqlite")
        if not os.path.exists(path):
            raise FileNotFoundError(f"{path}: no catalogue")
        self.path = path
        uri = "file:" + os.path.abspath(path).replace("?", "%3f").replace("#", "%23") + "?mode=ro"
        self.con = sqlite3.connect(uri, uri=True, isolation_level=None)
        self.con.execute("BEGIN")  # one read snapshot for the whole tool

    def execute(self, sql, params=()):
        """The cursor of one statement (parameters bound, as sqlite3's)."""
        return self.con.execute(sql, params)

    def run(self, sql, params=()):
        """(column names, rows) of one query."""
        cur = self.con.execute(sql, params)
        cols = [d[0] for d in cur.description]
        return cols, cur.fetchall()

    def dicts(self, sql, params=()):
        cols, rows = self.run(sql, params)
        return [dict(zip(cols, r)) for r in rows]

    def one(self, sql, params=()):
        r = self.dicts(sql, params)
        return r[0] if r else None

    def close(self):
        if self.con is not None:
            self.con.execute("COMMIT")
            self.con.close()
            self.con = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
