"""Evaluation: how well the drawings read as faces and as the person (judged by models the pipeline does not use)."""
