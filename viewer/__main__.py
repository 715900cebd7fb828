import sys

from .cli import exit_process, main

exit_process(sys.argv[1:], main())
