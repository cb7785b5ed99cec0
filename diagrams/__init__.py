"""Built-in scenarios: one YAML file per Drake diagram (loaded by drake_snake.scenario)."""
