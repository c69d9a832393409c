"""Shipped and generated maps: python scripts/maps.py list | show map=test:1000003 | generate split=test.

Thin wrapper: the body is driving/commands/maps.py, also run as `duckdrive maps ...`.
"""

from driving.commands.maps import main

if __name__ == "__main__":
    main()
