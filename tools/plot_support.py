"""What graspflow's plot scripts share: exit statuses (2 bad input, 3 matplotlib missing), reading
a graspflow JSON file of a given schema, and writing a PNG atomically."""
import json
import os
import sys


def die(status, message):
    print(f"{os.path.basename(sys.argv[0])}: {message}", file=sys.stderr)
    sys.exit(status)


def load_json(path, schema, what):
    """The JSON object in `path`; exits 2 unless it parses and its schema is `schema`."""
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except OSError as e:
        die(2, f"{path}: cannot read: {e.strerror}")
    except ValueError as e:
        die(2, f"{path}: not valid JSON: {e}")
    if not isinstance(doc, dict) or doc.get("schema") != schema:
        die(2, f"{path}: not a graspflow {what} (schema is not '{schema}')")
    return doc


def pyplot():
    """matplotlib.pyplot on the Agg backend; exits 3 when matplotlib is missing."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        die(3, f"matplotlib is missing for {sys.executable}: run tools/install-deps")
    return plt


def save(fig, final):
    """Writes the figure to `final` under a temporary name, then renames it."""
    temp = f"{final}.tmp.{os.getpid()}"
    try:
        fig.savefig(temp, format="png", dpi=100)
        os.replace(temp, final)
    except OSError as e:
        if os.path.exists(temp):
            os.remove(temp)
        die(2, f"{final}: cannot write: {e.strerror}")
