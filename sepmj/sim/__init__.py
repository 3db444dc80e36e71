"""The MuJoCo model, kinematics, the sims, the fused force pass and the batch engine."""
