# Tolerance of one joint, looked up by name.
# For each value: 0 = not given (the server's default applies),
# -1 = remove the tolerance (anything goes), > 0 = the tolerance itself.

string name
float64 position      # rad or m
float64 velocity      # rad/s or m/s
float64 acceleration  # rad/s^2 or m/s^2
