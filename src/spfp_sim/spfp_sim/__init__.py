"""The plant simulator node of spfp."""
