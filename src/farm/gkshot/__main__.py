# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
import sys

from gkshot.cli import main

sys.exit(main())
