"""Dynamic identification: the regressor, base parameters, excitation trajectories and estimation.

* :mod:`~symkin.identification.parameters` -- the standard parameters (Khalil's convention) and their layout;
* :mod:`~symkin.identification.regressor` -- ``Y(q, qd, qdd)`` by the Newton-Euler recursion;
* :mod:`~symkin.identification.base_parameters` -- Gautier's QR structure and exact groupings;
* :mod:`~symkin.identification.excitation` -- optimised finite-Fourier-series trajectories;
* :mod:`~symkin.identification.data` -- measured data (CSV), filtering and differentiation;
* :mod:`~symkin.identification.estimation` -- least squares, weighted, physically consistent.
"""
