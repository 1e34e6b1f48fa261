"""From tool poses to joint trajectories: planar arm kinematics (:mod:`.kinematics`), curve
discretisation into tool poses (:mod:`.path`), time parametrisation under joint limits
(:mod:`.timing`), the sampled joint trajectory (:mod:`.trajectory`) and what a position-mode
servo does under load (:mod:`.servo_dynamics`).
"""
