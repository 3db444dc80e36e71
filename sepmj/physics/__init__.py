"""Pure, batched force models and their scalar kernels (no MuJoCo state)."""
