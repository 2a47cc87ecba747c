"""The two-link arm of the paper (eq. 17-18, Table 1) and its FMU adapter."""
