# The lane reward plus progress_weight * (metres driven along the lane this
# step); 30 ~ 1/dt puts 1 m/s of progress on the scale of alpha * v.d.
_target_: rewards.progress.progress_reward
alpha: 1.0
beta: 10.0
gamma: 40.0
progress_weight: 30.0
off_road_value: -1000.0
collision_value: -1000.0
