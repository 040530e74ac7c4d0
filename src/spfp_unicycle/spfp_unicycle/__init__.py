"""The unicycle's controller node of spfp."""
