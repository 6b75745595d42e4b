# A task name that is not UTF-8 (found by make fuzz): refused with its line.
robot: panda
duration: 0.01
tasks: [{name: "pž", type: joints}]
stack: [["pž"]]
