"""The pictures room: every SVG and HTML picture of a run, a plan or a scene test, and what they show.

* canvas: the SVG canvas of the field, colours, badges, ``field_doc`` (the base; imports nothing else here).
* events: the numbered events (kicks, passes, saves, goals, switches, contacts) and the per-robot timelines
  found in a trajectory document.
* trajectory: the still picture of a run (`tactic sim/plan/run --svg`): paths, markers, legend, timeline strip.
* animation: the self-contained animation page (`--animation out.html`).
* plan: a plan as a trajectory document, and its picture with the search tree.
* rollout: the small picture written next to a scene test's report.

Imports go one way: canvas <- events <- trajectory <- animation, plan, rollout.
"""
