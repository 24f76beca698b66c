"""The rally simulator: ball physics, players, planning and rallies (DESIGN §7)."""
