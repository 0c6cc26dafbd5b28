"""Skills, Tactics and Plays (STP): the layer that turns a world picture into every robot's action.

The source document's model: a skill is an operator that writes a robot's action and raises a busy flag b
(``skills``); world functions and predicates are what guards read (``predicates``); a tactic is an automaton
whose state (sigma_i, V_i, b_i) moves by the transition function g each frame (``tactics``, its states compiled
to one function each by ``codegen``, with the tree-walking ``closures`` kept as the reference); a play puts
tactics on robots and a ``Controller`` ticks them all (``team``). ``context`` is what a skill or predicate sees;
``registry`` hands the built-ins and plugins to the compiler and to everything that runs tactics.
"""
