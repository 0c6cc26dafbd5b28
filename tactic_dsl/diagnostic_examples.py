"""The explanation and an example of every diagnostic code, for docs/diagnostics.md.

``tactic_dsl.docs`` compiles each example, renders the diagnostic it produces and writes the page, so the
messages shown are the compiler's own; tests/test_docs.py fails when the page is out of date or an example
stops producing its code.
"""

from __future__ import annotations

INTRO = """# Diagnostics

`tactic check` (and `tactic compile`, `tactic render`, the runtime's commands) reports every problem it finds
in a run, not only the first. Each diagnostic has a severity, a stable code, the file, line and column, the
span in the source, a message and usually a hint:

```text
FILE:LINE:COL: error[CODE]: message
LINE | the source line
       ^^^^ under the span
  help: how to fix it (with "did you mean X?" when a near name exists)
```

Errors make `tactic check` exit with 1; warnings do not, unless `--strict` is given. `--format json` prints
`{"diagnostics": [{"severity", "code", "message", "help", "file", "line", "column", "end_line",
"end_column"}...], "errors": N, "warnings": N}` on stdout for editors and CI (with `--strict`, warnings are
given severity `error`). Exit code 2 means the command itself was used wrongly (a path that does not exist,
an unknown option). The syntax of the language is in [language.md](language.md).

Each example below is checked by the tests (`tests/test_docs.py`): it produces the code shown, with the
message shown. Whatever the input, the answer is diagnostics, never a traceback: `python benchmarks/fuzz_v2.py`
feeds the compiler 100,000 generated files of the whole language, half of them broken token by token (0
tracebacks), and the tests run a few hundred of them."""

# code -> (explanation, {file name: text}); the first file is the one checked.
SECTIONS: dict[str, str | tuple[str, dict[str, str]]] = {
"E001": ("The text does not follow the grammar. The message names what was found and the hint what the parser "
         "expected at that point, in words (`a name`, `a quantity with a unit (like 2 m/s)`, `}`), or the fix when "
         "the words before say what was meant: a misspelt keyword (`wehn`: did you mean `when`?), a tactic or "
         "skill run without its parentheses (`runs goalkeeper`: reported at the name, write `goalkeeper()`), "
         "`robot 1` in a condition (write `robot(1)`), `goal never ...` (a goal is a condition; `never` belongs "
         "to `expect`). A word is read whole: `ball_in` is one name, even where a keyword (`ball`) could "
         "start. Also reported: "
         "NUL bytes, expressions nested deeper than 100 levels (see language.md), whole numbers of more than "
         "18 digits written "
         "where the grammar wants one, and a keyword used to name a declaration.",
         {"example.tactic": """tactic t() {
  start a
  state a = Stop() { when done a }
}
"""}),
"E002": ("A file named on the command line or in a `use` cannot be read: it does not exist, cannot be opened, "
         "is larger than 8 MiB (8,388,608 bytes; no more than that is ever read), or is not UTF-8 text. A `use` "
         "is resolved relative to the importing file, and `use` is not available in `compile_source` (there is "
         "no folder to resolve it in).",
         {"example.tactic": """use "commons.tactic"   # no such file next to this one
"""}),
"E004": ("A `use` that points outside the project root: an absolute path elsewhere, a `../` that climbs out, "
         "or a symbolic link whose target is outside. The project root is the nearest folder at or above the "
         "file named on the command line that holds `pyproject.toml` or `.git`, else the current folder; "
         "`tactic --root DIR` (or `compile_paths(..., root=DIR)`) names it. The file is not opened, so nothing "
         "of it is shown. A symbolic link found in a folder given to `tactic check` is held to the same rule.",
         {"example.tactic": """use "../../elsewhere/common.tactic"
"""}),
"E005": ("A `use` (or a file named on the command line) that is not a tactic file: a directory, a device, a pipe "
         "or socket, or a `use` of a name that does not end in `.tactic` or `.scene` (checked on the name and, "
         "for a symbolic link, on its target). Nothing of it is read.",
         {"example.tactic": """use "notes.txt"
"""}),
"E003": ("Files that `use` each other in a circle. Move what both need into a third file that each uses.",
         {"example.tactic": """use "other.tactic"
""", "other.tactic": """use "example.tactic"
"""}),
"E010": ("A name that is not declared and not in the registry: a skill, predicate, quantity, region, state, "
         "tactic, play, parameter, type or distribution; also `done` outside a clause. When a similar name "
         "exists the hint suggests it; when the name is declared in a loaded file that is not `use`d, the hint "
         "says which `use` line to add. The names of the registry are in [skills.md](skills.md).",
         {"example.tactic": """tactic t() {
  start a
  state a = GetBall() { when has_bal -> a }
}
"""}),
"E011": ("Two declarations with one name: states of a tactic, parameters, roles of a play, robots pinned "
         "twice, tactics/plays/scenes/skills across all files of the run, or a configured skill named like a "
         "primitive.",
         {"example.tactic": """tactic t() {
  start a
  state a = GetBall() { when has_ball -> a }
  state a = Stop() { when done -> a }
}
"""}),
"E012": ("An argument the callee does not have: a skill's, a world function's, a tactic's (in a role or a "
         "scene), a play's, or a robot spec field; also too many positional arguments, or a positional "
         "argument after a named one.",
         {"example.tactic": """tactic t() {
  start a
  state a = GoTo(targt = ball) { when done -> a }
}
"""}),
"E013": ("A required argument is missing (a skill parameter, a world function's argument, a tactic "
         "parameter without default), a distribution has the wrong number of arguments, or a play has no "
         "roles.",
         {"example.tactic": """tactic t() {
  start a
  state a = GoTo(speed = 1 m/s) { when done -> a }
}
"""}),
"E014": "An argument given twice.",
"E015": ("A value of the wrong kind: a number where a point is expected, a skill or a parameter used as a "
         "function, a `when` on something that is not a condition, `not`/`and`/`or` on numbers, arithmetic "
         "that does not exist (point * point), a distribution where values are required (tactic and play "
         "arguments, robot specs), `uniform(x)` on something other than a region.",
         {"example.tactic": """tactic t() {
  start a
  state a = GoTo(target = 2 m/s) { when done -> a }
}
"""}),
"E016": ("A quantity of the wrong dimension: a length where a speed is expected, a number without a unit "
         "where a unit is needed, a length compared with a duration, `+` of a length and a time, a probability "
         "with a unit, point coordinates that are not lengths.",
         {"example.tactic": """tactic t() {
  start a
  state a = GoTo(target = ball, speed = 2 m) { when done -> a }
}
"""}),
"E017": ("A value that cannot be right: a number too large to represent (or a whole number of more than 18 "
         "digits), a division by a constant zero, a "
         "negative constant magnitude (speed, length, duration, acceleration) given to a skill, "
         "`uniform(low, high)` with low > high, a negative standard deviation, a non-positive scene duration "
         "or robot spec value, zero seeds.",
         {"example.tactic": """tactic t() {
  start a
  state a = GetBall(speed = -1 m/s) { when has_ball -> a }
}
"""}),
"E020": ("A probability (of a branch, or of a scene expectation) outside [0, 1]. When the probability is an "
         "expression of parameters, it is checked with the parameters' defaults.",
         {"example.tactic": """tactic t() {
  start a
  state a = GetBall() { when has_ball: 1.2 -> a, -0.2 -> b }
  success state b
}
"""}),
"E021": ("The branch probabilities of a clause do not add up to 1 (checked when they are constants or "
         "parameters with defaults). A clause with one target needs no probability.",
         {"example.tactic": """tactic t() {
  start a
  state a = GetBall() { when has_ball: 0.5 -> a, 0.3 -> b }
  success state b
}
"""}),
"E030": "A tactic without a `start` line.",
"E031": "The `start` line names a state the tactic does not declare.",
"E032": "A tactic with more than one `start` line.",
"E040": ('A scene item given twice (`division`, `ball at`, `seed`, `duration`, `goal`, `play`), or a robot or '
         'opponent number placed twice. Keep one.',
         {"example.tactic": """tactic t() {
  start a
  state a = GetBall() { when has_ball -> a }
}

scene s {
  robot 0 at (0 m, 0 m) runs t()
  robot 0 at (1 m, 0 m) runs t()
}
"""}),
"E041": ('A division other than `A` or `B`.',
         {"example.tactic": """tactic t() {
  start a
  state a = GetBall() { when has_ball -> a }
}

scene s {
  division C
  robot 0 at (0 m, 0 m) runs t()
}
"""}),
"E042": ("A scene's placement, heading, velocity, path point, duration or spec value that is not a constant (a"
         " world function such as `ball` has no value before the scene starts).",
         {"example.tactic": """tactic t() {
  start a
  state a = GetBall() { when has_ball -> a }
}

scene s {
  robot 0 at ball runs t()
}
"""}),
"E043": ("A robot or the ball (placed or at its default place) outside the field walls of the scene's "
         "division. The error points at the position.",
         {"example.tactic": """tactic t() {
  start a
  state a = GetBall() { when has_ball -> a }
}

scene s {
  robot 0 at (7 m, 0 m) runs t()
}
"""}),
"E044": ('Two robots, or a robot and a placed ball, overlapping at the start (robots are 0.18 m wide, the ball '
         '0.043 m). Without `ball at` the ball is at its default place, at rest on the centre spot (0 m, 0 m), '
         'and is checked the same way.',
         {"example.tactic": """tactic t() {
  start a
  state a = GetBall() { when has_ball -> a }
}

scene s {
  ball at (1 m, 0 m)
  robot 0 at (1.05 m, 0 m) runs t()
}
"""}),
"E045": ('A scene that runs a play and also gives our robots tactics: the play assigns our robots their tactics.',
         {"example.tactic": """tactic t() {
  start a
  state a = GetBall() { when has_ball -> a }
}

play p() {
  role a = t() on robot 0
}

scene s {
  play p()
  robot 0 at (1 m, 0 m) runs t()
}
"""}),
"E046": ('A play that does not fit the scene: a role pinned to a robot the scene does not place, or more roles'
         ' than our robots.',
         {"example.tactic": """tactic t() {
  start a
  state a = GetBall() { when has_ball -> a }
}

play p() {
  role a = t() on robot 0
  role b = t() on robot 1
}

scene s {
  play p()
  robot 0 at (1 m, 0 m)
}
"""}),
"E047": ('A scene that places none of our robots: nothing would run a tactic.',
         {"example.tactic": """tactic t() {
  start a
  state a = GetBall() { when has_ball -> a }
}

scene s {
  opponent 0 at (1 m, 0 m)
}
"""}),
"E048": ('A play without roles.',
         {"example.tactic": """tactic t() {
  start a
  state a = GetBall() { when has_ball -> a }
}

play p() {
}
"""}),
"E049": ("An expectation whose window (`eventually ... within T`) or time (`... at T`) is longer than the "
         "scene's duration (5 s unless `duration` says otherwise): the scene would have to run longer than it "
         "says.",
         {"example.tactic": """tactic t() {
  start a
  state a = GetBall() { when has_ball -> a }
}

scene s {
  robot 0 at (1 m, 0 m) runs t()
  expect eventually has_ball within 1e9 s
}
"""}),
"E050": ("A scene's `spec \"FILE\"` that cannot be used: the file's own problem (an unknown name, a value that is not "
         "a number or out of range; the message gives the spec file's line and column). A spec file is held to "
         "the rule of `use` (a regular `.spec` file inside the project root, E004/E005). See "
         "[calibration.md](calibration.md).",
         {"example.scene": """use "t.tactic"

scene s {
  robot 0 at (1 m, 0 m) runs t()
  spec "field.spec"
}
""", "t.tactic": """tactic t() {
  start a
  state a = GetBall() { when has_ball -> a }
}
""", "field.spec": """[ball]
sliding_decel = fast
"""}),
"E051": ("A tactic run in the scene, an expectation, the goal or the scene's `goalkeeper N` names a robot "
         "(`robot(N)`) or opponent "
         "(`opponent(N)`) by a shirt number the scene does not place: at run time the name would stand for no "
         "robot. Checked with the tactic's arguments as the scene (or play) gives them; an opponent's tactic sees "
         "the teams swapped.",
         {"example.tactic": """tactic passer() {
  start get
  state get = GetBall() { when has_ball -> give }
  state give = Pass(receiver = robot(7)) { when done -> get }
}

scene s {
  robot 0 at (1 m, 0 m) runs passer()
  expect never has_ball(opponent(3))
}
"""}),
"E052": ("A name declared in two files that this file both uses (directly or through their `use`s): each "
         "file has its own names, so unrelated files may declare the same one, but here it is not clear which is "
         "meant. Write it qualified by the declaring file's name without its extension, `STEM.NAME`.",
         {"example.tactic": """use "left.tactic"
use "right.tactic"

scene s {
  robot 0 at (-1 m, 0 m) runs keeper()
}
""", "left.tactic": """tactic keeper() {
  start a
  state a = Block() { after 1 s -> a }
}
""", "right.tactic": """tactic keeper() {
  start a
  state a = Stop() { after 1 s -> a }
}
"""}),
"W100": "No sequence of clauses leads from the start state to this state: it is dead code.",
"W101": ("A state that is not terminal and has no clause: once entered, the tactic stays in it forever. "
         "Add a clause, or make it a `success state`/`failure state`; if the state should run its skill for "
         "good (a keeper that only blocks), write `stay` in its block: `state guard = Block() { stay }`. (For a "
         "skill that never finishes the hint does not suggest `when done`, which would give W104.) A play's "
         "state with no clause is warned about the same way; `stay` in its block says it is meant to last."),
"W102": ("A clause after an unconditional one (`otherwise`, `when true`, `after 0 s`) can never fire: the "
         "earlier clause always wins. Move the unconditional clause last."),
"W103": "A terminal state ends the tactic; clauses written on it are ignored.",
"W104": ("`done` holds when the state's skill reports its objective reached; some skills never do (`Block` "
         "keeps blocking), so `done` in their state never holds and the clause never fires. Use a condition "
         "on the world, or `after` a duration; if the state should run the skill for good, write `stay` "
         "instead of the clause. In a state that runs a tactic, `done` holds once that tactic ends: a tactic none "
         "of whose success or failure states can be reached never ends, and is warned about the same way."),
"W107": ("An unconditional clause (`otherwise`, `when true`, `after 0 s`) that leads back to its own state "
         "fires every frame: the state is re-entered 60 times a second, restarting `elapsed`, drawing its "
         "samples again and starting its skill over. A state stays active until one of its clauses fires, so "
         "remove the clause; write `stay` if the state has no other clause and should run for good.",
         {"example.tactic": """tactic keeper() {
  start guard
  state guard = Block(distance = 0.2 m) { otherwise -> guard }
}
"""}),
"W108": ("`succeeded` (`failed`) in a state that runs a tactic holds when that tactic reaches one of its "
         "success (failure) states; a tactic without such a state never gets there, so the clause never fires.",
         {"example.tactic": """tactic fetch() {
  start get
  state get = GetBall() { when has_ball -> got }
  success state got
}
tactic t() {
  start a
  state a = fetch() {
    when succeeded -> b
    when failed -> a
  }
  state b = Kick() { when done -> a }
}
"""}),
"E060": ("A memory value (`let`) read where it may not have been set yet: a value read in a state must be set "
         "at the top of the tactic, or in the state itself (before the read), or in every state that leads "
         "to it. A `let` at the top of the tactic reads only the ones above it. `let shots = shots + 1` in a "
         "state, with no `let shots = 0` at the top, reads `shots` before its first value.",
         {"example.tactic": """tactic t() {
  start get
  state get = GetBall() { when has_ball -> shoot }
  state aim = TurnWithBall(target = spot) {
    let spot ~ uniform(opponent_goal_mouth)
    when done -> shoot
  }
  state shoot = Kick(target = spot) { when done -> aim }
}
"""}),
"E061": ("A state may run another tactic (a sub-tactic), but a tactic may not run itself, directly or through "
         "other tactics: the stack of running tactics would have no end.",
         {"example.tactic": """tactic ping() {
  start a
  state a = pong() { when done -> a }
}
tactic pong() {
  start a
  state a = ping() { when done -> a }
}
"""}),
"E062": ("`succeeded` and `failed` are the outcomes of a sub-tactic: they exist only in the clauses of a state "
         "that runs a tactic. In a skill's state, use `done` or a condition on the world.",
         {"example.tactic": """tactic t() {
  start a
  state a = GetBall() { when succeeded -> b }
  state b = Kick() { when done -> a }
}
"""}),
"E063": ("A tactic has at most one `timeout`, and it leads to a success or failure state: it ends the tactic "
         "from whatever state it is in. Its time is positive: `timeout 0 s` would end the tactic in the frame it "
         "starts.",
         {"example.tactic": """tactic t() {
  timeout 10 s -> get
  start get
  state get = GetBall() { when has_ball -> shoot }
  state shoot = Kick() { when done -> get }
}
"""}),
"E064": ("A sub-tactic's arguments are bound once, when the parent tactic is put on its robot; the parent's "
         "memory, which changes as it runs, cannot be read there (nor a named condition that reads it). Pass "
         "a parameter or a world expression.",
         {"example.tactic": """tactic go(spot: point = (0 m, 0 m)) {
  start a
  state a = GoTo(target = spot) { when done -> ok }
  success state ok
}
tactic t() {
  let p ~ uniform(opponent_half)
  start a
  state a = go(spot = p) { when done -> a }
}
"""}),
"E065": ("`after N tries` counts how often a tactic's state was entered (the tactic keeps the count in its "
         "memory); a play's state keeps no such count. Count in the tactic a role runs, or let the play move on "
         "after a time or on a condition.",
         {"example.tactic": """tactic fetch() {
  start get
  state get = GetBall() { when has_ball -> got }
  success state got
}
play p() {
  role a = fetch()
  start trying
  state trying {
    after 3 tries -> trying
  }
}
"""}),
"E070": ("A `playbook` with no entries chooses no play in any game state. See language.md, \"Playbooks\".",
         {"example.tactic": """playbook standard {
}
"""}),
"E071": ("A scene's `referee COMMAND [us|them] [(x, y)] at T` line that cannot be given: an unknown command (the "
         "game controller's command names in lower case without the colour: `halt`, `stop`, `normal_start`, "
         "`force_start`, `prepare_kickoff`, `prepare_penalty`, `direct_free`, `timeout`, `ball_placement`), a team "
         "missing where the command is for one team (or given where it is for both), a ball placement without "
         "its target (or a target on another command), a time after the scene's end, or two commands at the "
         "same time.",
         {"example.tactic": """tactic t() {
  start a
  state a = Stop() { stay }
}

scene s {
  robot 0 at (1 m, 0 m) runs t()
  referee direct_free at 2 s
}
"""}),
"E072": ("`expect placed within TOL within T` judges the ball placements the scene's scripted referee orders "
         "(`referee ball_placement us (x, y) at T`); a scene without one has nothing to judge.",
         {"example.tactic": """tactic t() {
  start a
  state a = Stop() { stay }
}

scene s {
  robot 0 at (1 m, 0 m) runs t()
  duration 40 s
  expect placed within 0.15 m within 30 s
}
"""}),
"W120": ("A game state in which no entry of a playbook can apply (each entry's condition is false there): our "
         "robots would stand still in it. The game-state predicates (`stopped`, `our_kickoff`, ...) decide this; "
         "a condition on anything else about the world counts as possibly true. Add entries, or an `otherwise` "
         "entry last.",
         {"example.tactic": """tactic t() {
  start a
  state a = Stop() { stay }
}
play p() {
  role a = t()
}

playbook standard {
  when stopped or halted -> p()
  when running -> p()
}
"""}),
"W121": ("A playbook entry that can never be chosen: its condition holds in no game state (`stopped and "
         "running`), or wherever it could hold an entry ranked above it (a higher `priority`, or the same and "
         "written earlier) surely holds, so that one is chosen instead.",
         {"example.tactic": """tactic t() {
  start a
  state a = Stop() { stay }
}
play p() {
  role a = t()
}

playbook standard {
  otherwise -> p()
  when stopped -> p()
}
"""}),
"W106": ("A tactic or play parameter with the name of a predicate (`has_ball`): inside the declaration the "
         "name means the parameter, so a condition written with it no longer looks at the world. Usually a "
         "mistake; rename the parameter. (Other world functions, such as `distance`, may be shadowed on purpose "
         "and are not warned about.)",
         {"example.tactic": """tactic t(has_ball: bool = false) {
  start a
  state a = GetBall() { when has_ball -> a }
}
"""}),
}
EXTRA: dict[str, str] = {
"E014": """tactic t() {
  start a
  state a = GetBall(speed = 1 m/s, speed = 2 m/s) { when has_ball -> a }
}
""",
"E030": """tactic t() {
  state a = GetBall() { when has_ball -> a }
}
""",
"E031": """tactic t() {
  start get_bal
  state get_ball = GetBall() { when has_ball -> get_ball }
}
""",
"E032": """tactic t() {
  start a
  start b
  state a = GetBall() { when has_ball -> b }
  state b = Stop() { when done -> a }
}
""",
"W100": """tactic t() {
  start a
  state a = GetBall() { when has_ball -> a }
  state lost = Stop() { when done -> a }
}
""",
"W101": """tactic t() {
  start a
  state a = GetBall() { when has_ball -> b }
  state b = Stop()
}
""",
"W102": """tactic t() {
  start a
  state a = GetBall() {
    otherwise -> c
    when has_ball -> b
  }
  success state b
  failure state c
}
""",
"W103": """tactic t() {
  start a
  state a = GetBall() { when has_ball -> b }
  success state b {
    when done -> a
  }
}
""",
"W104": """tactic t() {
  start guard
  state guard = Block() { when done -> fetch }
  state fetch = GetBall() { when has_ball -> guard }
}
""",
}


def examples() -> dict[str, tuple[str, dict[str, str]]]:
    """code -> (explanation, files of the example; the first is the one to check)."""
    out: dict[str, tuple[str, dict[str, str]]] = {}
    for code, entry in SECTIONS.items():
        if isinstance(entry, str):
            out[code] = (entry, {"example.tactic": EXTRA[code]})
        else:
            out[code] = entry
    return out
