"""Drake models of the arm (package.xml, SDF); shipped in the wheel as drake_snake.models."""
