"""End to end: photo -> aligned face -> avatar -> contours -> strokes -> plan -> drawing."""
