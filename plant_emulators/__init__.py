"""The rig side of afc-hil: plant back ends, instruments, disturbances."""
