name: bad
robot: panda
rate_hz: 1000
duration: 4.0
tasks:
  - {name: ee, type: frame, frame: panda_hand_tcp,
     motion: [{offset_m: [0, 0.1, 0], start: 1.0, duration: 1.0}, {offset_m: [0, 0, 0], start: 1.5, duration: 1.0}]}
stack: [[ee]]
