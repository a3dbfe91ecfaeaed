"""robocodraw: photo -> cartoon avatar -> contours -> strokes -> drawing path -> robot or plotter."""

__version__ = "0.1.0"
