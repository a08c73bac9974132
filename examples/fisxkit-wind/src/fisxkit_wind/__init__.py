"""fisxkit-wind: example fisxkit plugins (wind-drag, lennard-jones, gust); see README.md."""
