"""``python -m rwsdk`` is the ``rwsdk`` command."""

import sys

from rwsdk.cli.main import main

sys.exit(main())
