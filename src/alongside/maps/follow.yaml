# Person-following world (thesis ch. 5.3, Fig. 5.4 (a), Fig. 5.6): a 16 m × 16 m room with
# obstacles between the robot's start region and the target person, who stands 6–9 m ahead of
# it facing +x. The robot must navigate round the obstacles, then attend him at his left or
# right (the attending spots (11, 9) and (11, 7) are at least 1.5 m from every obstacle).
version: 1
name: follow
description: 16 m room with obstacles; person at (11, 8) facing +x, robot starts 6-9 m behind
width: 16.0
height: 16.0
border_walls: true
cylinders:
  - {x: 7.5, y: 5.6, r: 0.4}
  - {x: 7.8, y: 10.6, r: 0.5}
  - {x: 3.5, y: 2.5, r: 0.4}
  - {x: 13.0, y: 3.5, r: 0.5}
  - {x: 10.0, y: 13.5, r: 0.4}
boxes:
  - {x: 7.6, y: 8.0, w: 0.6, h: 1.6, yaw_deg: 0}      # right between the robot and the person
  - {x: 12.8, y: 12.6, w: 1.2, h: 0.8, yaw_deg: 30}
  - {x: 4.0, y: 13.6, w: 1.6, h: 0.6, yaw_deg: -20}
  - {x: 10.5, y: 3.0, w: 1.0, h: 0.6, yaw_deg: 60}
person: {x: 11.0, y: 8.0, heading_deg: 0}
robot_start_region:
  x: [2.0, 5.0]
  y: [5.0, 11.0]
  yaw_deg: [-45, 45]
