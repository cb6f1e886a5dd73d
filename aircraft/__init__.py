"""aircraft package."""
