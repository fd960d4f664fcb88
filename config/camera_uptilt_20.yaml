# The vehicle with its camera tilted up by 20° about the body's y axis (model::tiltedUp of the
# default mount), as racing quadrotors carry it: a landmark ahead at the vehicle's height appears
# at s_y = tan 20° = 0.36 when level, so the body may pitch 20° + atan(0.65) = 53.0° towards it
# before it reaches the top FOV bound s_min,y = −0.65 (33.0° with the level camera). On the 8 m
# quarter circle that raises the speed at which the turn alone uses up the FOV bound from 7.14 to
# 10.21 m/s (experiments/include/pcvpc/experiments/fastest_arc.hpp, fovLimitedCruiseSpeed). The
# vehicle, the estimator and the controller's model must carry the same mount; scenario files
# cannot, so pass this file with --config to pcvpc_lockstep or pcvpc_experiment.
sim:
  camera_mount:
    q_bc: [0.579228, -0.405580, 0.405580, -0.579228]
estimator:
  camera_mount:
    q_bc: [0.579228, -0.405580, 0.405580, -0.579228]
controller:
  camera_mount:
    q_bc: [0.579228, -0.405580, 0.405580, -0.579228]
