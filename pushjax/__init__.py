"""pushjax: contact-aware reaching and pushing with MJX + Brax SAC (Wang et al., 2023)."""
