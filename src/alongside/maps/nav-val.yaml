# Navigation validation map (thesis ch. 3.3.1.1, Fig. 3.5 (b)): the training room, start and
# goals, with new static obstacles: several boxes (some rotated) and several static human
# models. Every goal stays reachable through gaps of at least 0.9 m.
version: 1
name: nav-val
description: the nav-train room with boxes and static human models instead of cylinders
width: 10.0
height: 10.0
border_walls: true
boxes:
  - {x: 5.0, y: 3.8, w: 1.4, h: 0.6, yaw_deg: 0}     # straight ahead of the start
  - {x: 2.8, y: 5.4, w: 1.0, h: 0.8, yaw_deg: 30}    # on the start → (2, 8) line
  - {x: 7.2, y: 5.4, w: 1.0, h: 0.8, yaw_deg: -30}   # on the start → (8, 8) line
  - {x: 8.2, y: 2.2, w: 0.8, h: 0.8, yaw_deg: 45}    # clutter, right
  - {x: 1.6, y: 2.8, w: 0.6, h: 1.2, yaw_deg: 15}    # clutter, left
humans:
  - {x: 5.0, y: 6.4, heading_deg: -90}               # faces the robot, in front of (5, 8)
  - {x: 3.6, y: 7.6, heading_deg: 0}                 # beside goal (2, 8)
  - {x: 6.6, y: 7.9, heading_deg: 200}               # beside goal (8, 8)
  - {x: 8.7, y: 4.3, heading_deg: 120}               # right side
robot_starts:
  - {x: 5.0, y: 1.0, yaw_deg: 90}
goals:
  - [2.0, 8.0]
  - [5.0, 8.0]
  - [8.0, 8.0]
