"""The built-in skills and world functions' signatures (generated from the runtime's registry by
`python -m tactic_dsl.docs`; do not edit by hand; tests/test_docs.py fails when it is out of date).

The compiler checks against these without importing the runtime (registry.compiler_registry).
"""

# ruff: noqa: E501

from typing import Any

SKILLS: dict[str, tuple[list[dict[str, Any]], str, bool]] = {
    'GoTo': ([{'name': 'target', 'type': 'point', 'doc': 'where to drive'}, {'name': 'orientation', 'type': 'angle', 'doc': "final heading; left out: face the direction of travel's end", 'optional': True}, {'name': 'speed', 'type': 'speed', 'default': '2 m/s', 'doc': 'top speed while driving'}, {'name': 'tolerance', 'type': 'length', 'default': '2 cm', 'doc': 'position reached within this distance'}, {'name': 'angle_tolerance', 'type': 'angle', 'default': '2 deg', 'doc': 'heading reached within this angle'}, {'name': 'face', 'type': 'point', 'doc': 'instead of an orientation, end facing this point', 'optional': True}], 'Drive to a pose with PI position and orientation control; done when positioned and oriented.', True),
    'GetBall': ([{'name': 'speed', 'type': 'speed', 'default': '1.5 m/s', 'doc': 'approach speed'}, {'name': 'face', 'type': 'point', 'default': 'opponent_goal', 'doc': 'approach the ball from the side opposite this point'}], 'Approach the ball and capture it with the dribbler; done when the robot has the ball.', True),
    'Dribble': ([{'name': 'target', 'type': 'point', 'doc': 'where to take the ball'}, {'name': 'speed', 'type': 'speed', 'default': '0.8 m/s', 'doc': 'top speed with the ball'}, {'name': 'tolerance', 'type': 'length', 'default': '5 cm', 'doc': 'target reached within this distance'}], 'Move with the ball held by the dribbler to a point; done at the point (busy while the ball is held).', True),
    'TurnWithBall': ([{'name': 'target', 'type': 'point', 'doc': 'point to face'}, {'name': 'tolerance', 'type': 'angle', 'default': '3 deg', 'doc': 'aimed within this angle'}, {'name': 'angular_speed', 'type': 'angular_speed', 'default': '3 rad/s', 'doc': 'turning speed (fast turns lose the ball)'}], 'Turn around the ball keeping it at the dribbler until facing the target; done when aimed.', True),
    'Kick': ([{'name': 'target', 'type': 'point', 'default': 'opponent_goal', 'doc': 'where to kick'}, {'name': 'speed', 'type': 'speed', 'default': '5 m/s', 'doc': 'ball speed (at most 6.5 m/s)', 'max': '6.5 m/s'}, {'name': 'tolerance', 'type': 'angle', 'default': '3 deg', 'doc': 'kick only when aimed within this angle'}], 'Aim at the target, then kick the ball along the heading; done when the ball has left.', True),
    'Chip': ([{'name': 'target', 'type': 'point', 'doc': 'where the ball should land'}, {'name': 'speed', 'type': 'speed', 'default': '3 m/s', 'doc': 'chip speed (at most 4 m/s)', 'max': '4 m/s'}, {'name': 'tolerance', 'type': 'angle', 'default': '3 deg', 'doc': 'chip only when aimed within this angle'}], 'Aim at the target, then chip the ball over robots; done when the ball has left.', True),
    'Pass': ([{'name': 'receiver', 'type': 'robot', 'default': 'nearest_teammate', 'doc': 'who receives'}, {'name': 'speed', 'type': 'speed', 'default': '3 m/s', 'doc': 'pass speed (at most 6.5 m/s)', 'max': '6.5 m/s'}, {'name': 'tolerance', 'type': 'angle', 'default': '3 deg', 'doc': 'pass only when aimed within this angle'}], 'Aim at a teammate and kick the ball to it; done when the ball has left.', True),
    'Receive': ([{'name': 'position', 'type': 'point', 'doc': 'where to wait; left out: where the robot stands', 'optional': True}, {'name': 'speed', 'type': 'speed', 'default': '2 m/s', 'doc': 'top speed when moving to intercept'}], "Wait at a point facing the ball, move onto the ball's path and catch it; done when it has the ball.", True),
    'Wait': ([{'name': 'duration', 'type': 'duration', 'default': '1 s', 'doc': 'how long'}], 'Stand still (facing the ball) for a duration; done afterwards.', True),
    'Block': ([{'name': 'threat', 'type': 'point', 'default': 'ball', 'doc': 'what to block'}, {'name': 'guard', 'type': 'point', 'default': 'own_goal', 'doc': 'what to protect'}, {'name': 'distance', 'type': 'length', 'default': '0.5 m', 'doc': 'distance from the guarded point along the line'}, {'name': 'speed', 'type': 'speed', 'default': '3 m/s', 'doc': 'top speed'}], 'Stay on the line between the threat and the guarded point; never done.', False),
    'Stop': ([], 'Brake to a standstill, dribbler off; done when stopped.', True),
    'Formation': ([{'name': 'slot', 'type': 'number', 'default': '0', 'doc': 'which place of the formation: 0, 1, 2, ...', 'whole': True}, {'name': 'distance', 'type': 'length', 'default': '0.9 m', 'doc': 'how far from the ball the places around it are'}, {'name': 'speed', 'type': 'speed', 'default': '3 m/s', 'doc': 'top speed (the rules cap it under STOP)'}], 'Hold place ``slot`` of the standard formation of the game state, facing the ball; never done.', False),
    'PlaceBall': ([{'name': 'target', 'type': 'point', 'doc': 'where the ball is to be placed (e.g. placement_target)'}, {'name': 'tolerance', 'type': 'length', 'default': '5 cm', 'doc': 'the ball counts as there within this distance'}, {'name': 'speed', 'type': 'speed', 'default': '0.8 m/s', 'doc': 'top speed with the ball'}, {'name': 'back_off', 'type': 'length', 'default': '0.15 m', 'doc': 'how far the robot backs away from the placed ball'}], 'Bring the ball to a target, release it and back off; done when the ball lies within ``tolerance`` of', True),
}

FUNCTIONS: dict[str, tuple[list[dict[str, Any]], str, str]] = {
    'ball': ([], 'point', "The ball's position."),
    'self': ([], 'robot', 'The robot this tactic runs on.'),
    'nearest_teammate': ([], 'robot', 'The teammate nearest to this robot (this robot itself when it has no teammate).'),
    'nearest_opponent': ([], 'robot', 'The opponent nearest to this robot (this robot itself when there is no opponent).'),
    'opponent_nearest_ball': ([], 'robot', 'The opponent nearest to the ball.'),
    'robot': ([{'name': 'id', 'type': 'number', 'doc': 'shirt number of our robot', 'whole': True}], 'robot', 'Our robot with the given shirt number.'),
    'opponent': ([{'name': 'id', 'type': 'number', 'doc': 'shirt number of the opponent', 'whole': True}], 'robot', 'The opponent robot with the given shirt number.'),
    'field': ([], 'region', 'The field (as a point: its centre).'),
    'own_half': ([], 'region', 'The own half (as a point: its centre).'),
    'opponent_half': ([], 'region', 'The opponent half (as a point: its centre).'),
    'own_goal': ([], 'region', 'The own goal (as a point: the centre of our goal line).'),
    'opponent_goal': ([], 'region', 'The opponent goal (as a point: the centre of their goal line).'),
    'own_goal_mouth': ([], 'region', 'The own goal mouth (as a point: its centre).'),
    'opponent_goal_mouth': ([], 'region', 'The opponent goal mouth (as a point: its centre).'),
    'own_defense_area': ([], 'region', 'The own defense area (as a point: the centre of our goal line).'),
    'opponent_defense_area': ([], 'region', 'The opponent defense area (as a point: the centre of their goal line).'),
    'center_circle': ([], 'region', 'The center circle (as a point: its centre).'),
    'has_ball': ([{'name': 'who', 'type': 'robot', 'default': 'self'}], 'bool', 'The robot holds the ball at its dribbler (break-beam).'),
    'ball_in': ([{'name': 'region', 'type': 'region'}], 'bool', 'The ball is inside the region.'),
    'inside': ([{'name': 'what', 'type': 'point'}, {'name': 'region', 'type': 'region'}], 'bool', 'A point (or robot) is inside the region.'),
    'aimed_at': ([{'name': 'target', 'type': 'point'}, {'name': 'tolerance', 'type': 'angle', 'default': '5 deg'}, {'name': 'who', 'type': 'robot', 'default': 'self'}], 'bool', "The robot's heading points at the target within the tolerance."),
    'clear_path': ([{'name': 'start', 'type': 'point'}, {'name': 'end', 'type': 'point'}, {'name': 'margin', 'type': 'length', 'default': '0.12 m'}], 'bool', 'No robot other than one at the start or end lies within the margin of the segment.'),
    'ball_toward': ([{'name': 'region', 'type': 'region'}, {'name': 'margin', 'type': 'length', 'default': '0.1 m'}, {'name': 'min_speed', 'type': 'speed', 'default': '0.3 m/s'}], 'bool', 'The ball moves (faster than min_speed) on a straight line that enters the region grown by margin.'),
    'ball_crossing': ([{'name': 'line', 'type': 'region', 'doc': 'a segment, e.g. own_goal_mouth'}], 'point', "Where the ball's straight path crosses the line of a segment (clamped to the segment); the segment's centre when the ball is still or moving away."),
    'distance': ([{'name': 'a', 'type': 'point'}, {'name': 'b', 'type': 'point'}], 'length', 'Distance between two points (robots count as their centre).'),
    'ball_speed': ([], 'speed', "The ball's speed."),
    'speed': ([{'name': 'who', 'type': 'robot', 'default': 'self'}], 'speed', "A robot's speed."),
    'orientation': ([{'name': 'who', 'type': 'robot', 'default': 'self'}], 'angle', "A robot's heading, counter-clockwise from +x (toward the opponent goal)."),
    'heading_error': ([{'name': 'target', 'type': 'point'}, {'name': 'who', 'type': 'robot', 'default': 'self'}], 'angle', "Signed angle from the robot's heading to the direction of the target."),
    'elapsed': ([], 'duration', 'Time spent in the active state.'),
    'time': ([], 'duration', 'World time since the start of the run.'),
    'x': ([{'name': 'p', 'type': 'point'}], 'length', 'x coordinate (toward the opponent goal).'),
    'y': ([{'name': 'p', 'type': 'point'}], 'length', 'y coordinate (to the left).'),
    'halted': ([], 'bool', 'The referee has halted the game (HALT): no robot may move.'),
    'stopped': ([], 'bool', 'The game is stopped (STOP): at most 1.5 m/s, 0.5 m from the ball, no kicks.'),
    'running': ([], 'bool', 'Open play: the ball is in play after a restart, or FORCE_START.'),
    'our_kickoff': ([], 'bool', 'Our kickoff: its preparation, then after NORMAL_START until the ball is in play.'),
    'their_kickoff': ([], 'bool', 'Their kickoff: its preparation, then after NORMAL_START until the ball is in play.'),
    'our_penalty': ([], 'bool', 'Our penalty kick (prepared or taken).'),
    'their_penalty': ([], 'bool', 'Their penalty kick (prepared or taken).'),
    'our_free_kick': ([], 'bool', 'Our free kick (DIRECT_FREE), until the ball is in play.'),
    'their_free_kick': ([], 'bool', 'Their free kick (DIRECT_FREE), until the ball is in play.'),
    'our_ball_placement': ([], 'bool', 'We are to place the ball at `placement_target` (BALL_PLACEMENT).'),
    'their_ball_placement': ([], 'bool', 'They place the ball: keep 0.5 m from the ball and from its way to the target.'),
    'our_timeout': ([], 'bool', "Our team's timeout."),
    'their_timeout': ([], 'bool', "The other team's timeout."),
    'preparing': ([], 'bool', 'A kickoff or penalty is being prepared: the ball may not be touched until NORMAL_START.'),
    'game_break': ([], 'bool', 'Between the halves, before the game, or after it.'),
    'ball_in_play': ([], 'bool', "The ball is in play: it moved 0.05 m after the restart's kick, or the restart timed out (in open play always)."),
    'placement_target': ([], 'point', "Where the ball is to be placed (BALL_PLACEMENT's designated position, in our team's frame); the ball's position when the referee names none."),
    'game_state_time': ([], 'duration', "Time since the game state began (since the referee's last command took effect, or the ball came into play)."),
}

# The built-in world's field walls (x, y) per division and default body radii, m.
GEOMETRY: dict[str, Any] = {'walls': {'A': (6.6, 4.8), 'B': (4.8, 3.3)}, 'robot_radius': 0.09, 'ball_radius': 0.0215}
