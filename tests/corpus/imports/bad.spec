[ball]
sliding_decel = fast
