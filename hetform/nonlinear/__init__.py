"""The nonlinear closed loop: equilibria and simulation."""
