"""What happens to the vehicle: faults, disturbances, the morphing schedule, references."""
