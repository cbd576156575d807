"""True-model UVMS simulator: fixed-step integration, disturbances, lockstep/real-time stepping."""
