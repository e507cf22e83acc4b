"""Duan et al.: sequential learning from demonstration of motion (OS-ELM DS) and variable impedance."""
