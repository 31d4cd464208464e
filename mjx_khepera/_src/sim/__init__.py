"""The simulated world: the arena as a MuJoCo model (`arena`), Webots' sensor and drive models (`sensors`,
`kinematics`), the traced settings (`params`) and the pure environment functions on MJX (`env`)."""
