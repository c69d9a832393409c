"""Drive the lane world with the PD controller: python scripts/drive.py env.kwargs.map=town steps=600.

Thin wrapper: the body is driving/commands/drive.py, also run as `duckdrive drive ...`.
"""

from driving.commands.drive import main

if __name__ == "__main__":
    main()
