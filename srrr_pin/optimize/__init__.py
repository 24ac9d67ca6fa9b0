"""Design optimisation (issue 29), its first brick: design variables and exact frequency derivatives."""

from .derivatives import (
    CLUSTER_RTOL,
    FrequencyDerivatives,
    compute_frequency_derivatives,
    eigenvalue_clusters,
    eigenvalue_derivatives,
    frequency_derivatives,
    matrix_derivatives,
)
from .variables import DesignVariable, model_at, parse_variable, variable_value, with_value

__all__ = ["CLUSTER_RTOL", "DesignVariable", "FrequencyDerivatives", "compute_frequency_derivatives",
           "eigenvalue_clusters", "eigenvalue_derivatives", "frequency_derivatives", "matrix_derivatives", "model_at",
           "parse_variable", "variable_value", "with_value"]
