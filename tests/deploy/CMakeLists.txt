# The bundle of configs/sim-oval.json holds orb, histogram, sim and odometry.
bearnav_add_script_test(NAME deploy.bundle SCRIPT deploy_test.sh PLUGINS orb histogram sim odometry)
