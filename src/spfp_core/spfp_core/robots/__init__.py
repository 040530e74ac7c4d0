"""The robots: each kind's model, path-following controller and plant (`unicycle`, `arm`), and the
actuator limits and safe inputs every plant applies (`safety`)."""
