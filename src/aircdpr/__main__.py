import sys

try:
    from .cli import entry
except KeyboardInterrupt:  # Ctrl-C while the libraries load: the same one line as later
    print("aircdpr: aborted", file=sys.stderr)
    sys.exit(130)

entry()
