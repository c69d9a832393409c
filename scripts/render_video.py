"""Evaluation videos: python scripts/render_video.py checkpoint=RUN_DIR episodes=3.

Thin wrapper: the body is driving/commands/render_video.py, also run as `duckdrive render ...`.
"""

from driving.commands.render_video import main

if __name__ == "__main__":
    main()
