# Attending world (thesis ch. 4.3, Fig. 4.4): an empty world with the target person at rest in
# the middle, facing +x. The robot starts behind him: 1.5–4 m behind, up to 2 m to either side,
# heading roughly the way he faces. The border walls are far away (8 m or more from the person).
version: 1
name: attend
description: open 20 m world, person at rest at (10, 10) facing +x, robot starts behind him
width: 20.0
height: 20.0
border_walls: true
person: {x: 10.0, y: 10.0, heading_deg: 0}
robot_start_region:
  x: [6.0, 8.5]          # 1.5–4 m behind the person
  y: [8.0, 12.0]         # ±2 m to his side
  yaw_deg: [-30, 30]     # roughly his heading (+x)
