"""Exchange with other FMI tools: SSP packages of the formation and cross-check results."""
