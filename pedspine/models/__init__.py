"""The pediatric models (reference paper §2.2): scaling of the adult base models by age and sex."""
