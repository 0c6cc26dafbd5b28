"""Runtime of the tactic language: physics world, skills, tactic execution, planner, radio, scene tests."""
