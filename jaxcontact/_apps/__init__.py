"""Applications: figures, the reproduction of the paper, and its report."""
