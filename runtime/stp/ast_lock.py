"""One lock for the conversions between Python's ``ast`` objects and its compiler's own tree.

Python 3.11 keeps one recursion count per process for them: two threads converting at once (a threaded live
planner compiling its tactics while the main thread compiles its own) can fail with "SystemError: AST constructor
recursion depth mismatch". Every ``ast.parse`` and ``compile(tree)`` of the tactic compiler (runtime.stp.codegen)
and of the skills' written-out functions (runtime.stp.skills.inline) runs under it, one at a time.
"""

from __future__ import annotations

import threading

AST_LOCK = threading.Lock()
