"""The plant simulator node of spfp (/plant_sim): an adapter of spfp_core.team.plant.PlantSession.

May import spfp_core, spfp_ros, rclpy and the message packages."""
