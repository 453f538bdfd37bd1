"""Physical values: materials, contacts, the force models, and the paper's parameter tables."""
