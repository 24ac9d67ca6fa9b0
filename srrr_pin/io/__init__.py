"""Input and output: strict tables (file, row and column in every error) and the measured-data folder."""
