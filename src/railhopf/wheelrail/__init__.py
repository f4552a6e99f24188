"""Real wheel and rail profiles: profiles, equivalent conicity (EN 15302), contact geometry."""
