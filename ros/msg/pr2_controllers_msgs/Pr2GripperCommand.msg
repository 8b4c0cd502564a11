# Gripper opening (m) and the largest effort allowed (N; negative = no limit).
float64 position
float64 max_effort
