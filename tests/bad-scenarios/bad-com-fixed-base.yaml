name: bad
robot: panda
rate_hz: 1000
duration: 1.0
tasks:
  - {name: com, type: com}
stack: [[com]]
