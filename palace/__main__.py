import sys

from palace.cli import main

sys.exit(main())
