"""What a run leaves for people: pictures, report.md, the dissertation figures, Rerun replay, regression."""
