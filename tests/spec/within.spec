soon: within 3 holding(b)
