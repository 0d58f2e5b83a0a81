# Narrow corridor with dense obstacles and a moving target person (thesis ch. 5.3, Fig. 5.4 (b),
# Fig. 5.7): 54 m long in x, 4 m wide. The person starts at x = 25 m and walks at 0.5 m/s to the
# waiting point at x = 16 m; the robot starts at x = 48 m facing -x. Between them a slalom of
# boxes from alternate walls; along the person's walk only wall-side obstacles (the middle
# band y ∈ [0.8, 3.2] stays free); x ∈ [12, 20] around the waiting point is open for attending.
version: 1
name: corridor
description: 54 m × 4 m corridor, dense obstacles, person walks x = 25 → 16 m, robot starts at x = 48 m
width: 54.0
height: 4.0
border_walls: true
cylinders:
  # far end, beyond the waiting point
  - {x: 3.0, y: 0.6, r: 0.35}
  - {x: 6.0, y: 3.4, r: 0.35}
  # along the person's walk: wall-side only
  - {x: 21.0, y: 0.45, r: 0.3}
  - {x: 22.5, y: 3.55, r: 0.3}
  - {x: 26.0, y: 3.55, r: 0.3}
  # in the corners of the slalom pockets
  - {x: 29.3, y: 3.6, r: 0.25}
  - {x: 34.2, y: 0.4, r: 0.25}
  - {x: 39.3, y: 3.6, r: 0.25}
  - {x: 44.2, y: 0.4, r: 0.25}
  # near the robot start, beside its way
  - {x: 46.4, y: 3.4, r: 0.3}
boxes:
  - {x: 9.0, y: 0.4, w: 1.0, h: 0.8, yaw_deg: 0}
  - {x: 24.0, y: 0.35, w: 1.2, h: 0.7, yaw_deg: 0}
  # slalom: 0.6 m thick, 2 m deep, alternately from the bottom and the top wall, 1.9 m apart
  - {x: 28.0, y: 1.0, w: 0.6, h: 2.0, yaw_deg: 0}
  - {x: 30.5, y: 3.0, w: 0.6, h: 2.0, yaw_deg: 0}
  - {x: 33.0, y: 1.0, w: 0.6, h: 2.0, yaw_deg: 0}
  - {x: 35.5, y: 3.0, w: 0.6, h: 2.0, yaw_deg: 0}
  - {x: 38.0, y: 1.0, w: 0.6, h: 2.0, yaw_deg: 0}
  - {x: 40.5, y: 3.0, w: 0.6, h: 2.0, yaw_deg: 0}
  - {x: 43.0, y: 1.0, w: 0.6, h: 2.0, yaw_deg: 0}
  - {x: 36.8, y: 3.6, w: 0.5, h: 0.5, yaw_deg: 45}
  - {x: 31.8, y: 0.4, w: 0.5, h: 0.5, yaw_deg: 45}
person:
  kind: path
  path: [[25.0, 2.0], [16.0, 2.0]]   # starts at path[0], stops at the waiting point
  speed: 0.5
  heading_deg: 180
robot_starts:
  - {x: 48.0, y: 2.0, yaw_deg: 180}
