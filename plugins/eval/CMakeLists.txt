# Placeholder until eval.trajectory lands.
