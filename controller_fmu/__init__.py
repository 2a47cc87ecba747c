"""The FL-CMBPC controller: a pure-Python core and its FMU adapter."""
