# (placeholder: rules added by a later change)
