"""Statics: external loads, inverse dynamics, static optimisation (reserves, the QP, its
solvers and result) and the loads on every intervertebral joint."""
