# Dynamic person-following world (thesis ch. 6.2, Fig. 6.4): the `follow` room — obstacles
# between the robot's start region and the target person at (11, 8) — with six APF pedestrians
# (SPEC §6) walking between goals across the room, two of them past the person's attending spots.
# Every goal keeps at least 1 m from the bodies (the potential field's rest point lies short of a
# goal nearer a body than its range).
version: 1
name: follow-crowd
description: follow room with 6 APF pedestrians crossing it; person at (11, 8) facing +x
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
  - {x: 7.6, y: 8.0, w: 0.6, h: 1.6, yaw_deg: 0}
  - {x: 12.8, y: 12.6, w: 1.2, h: 0.8, yaw_deg: 30}
  - {x: 4.0, y: 13.6, w: 1.6, h: 0.6, yaw_deg: -20}
  - {x: 10.5, y: 3.0, w: 1.0, h: 0.6, yaw_deg: 60}
humans:
  # across the room, left to right and back
  - {x: 2.0, y: 14.5, kind: apf, goals: [[14.0, 14.5], [2.0, 14.5]], speed: 0.8}
  - {x: 14.5, y: 1.5, kind: apf, goals: [[1.5, 1.5], [14.5, 1.5]], speed: 0.7}
  # past the person's spots, in front of and behind him
  - {x: 11.8, y: 14.6, kind: apf, goals: [[12.0, 1.5], [11.8, 14.6]], speed: 0.6}
  - {x: 9.5, y: 2.0, kind: apf, goals: [[9.5, 14.5], [9.5, 2.0]], speed: 0.5}
  # diagonals through the middle of the room
  - {x: 6.0, y: 2.5, kind: apf, goals: [[14.5, 10.0], [6.0, 2.5]], speed: 0.9}
  - {x: 5.5, y: 14.0, kind: apf, goals: [[14.5, 6.0], [5.5, 14.0]], speed: 0.7}
person: {x: 11.0, y: 8.0, heading_deg: 0}
robot_start_region:
  x: [2.0, 5.0]
  y: [5.0, 11.0]
  yaw_deg: [-45, 45]
