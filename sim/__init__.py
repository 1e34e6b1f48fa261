"""wireplan sim: MuJoCo models of the cell (arms, grippers, blade, wire) built from the configs."""
