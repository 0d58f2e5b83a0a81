# Navigation training map (thesis ch. 3.3.1.1, Fig. 3.5 (a)): a 10 m × 10 m room with four
# cylinders, one robot start and three goal candidates (one drawn per episode). The cylinders sit
# on or beside the straight line from the start to every goal, so no goal is reached by driving
# straight, while every gap between two obstacles (or an obstacle and a wall) is at least 1 m.
version: 1
name: nav-train
description: 10 m room, 4 cylinders, one start, goals (2,8), (5,8), (8,8)
width: 10.0
height: 10.0
border_walls: true
cylinders:
  - {x: 5.0, y: 4.0, r: 0.5}    # on the start → (5, 8) line
  - {x: 3.0, y: 5.8, r: 0.5}    # on the start → (2, 8) line
  - {x: 7.0, y: 5.8, r: 0.5}    # on the start → (8, 8) line
  - {x: 5.0, y: 6.6, r: 0.5}    # second screen in front of (5, 8)
robot_starts:
  - {x: 5.0, y: 1.0, yaw_deg: 90}
goals:
  - [2.0, 8.0]
  - [5.0, 8.0]
  - [8.0, 8.0]
