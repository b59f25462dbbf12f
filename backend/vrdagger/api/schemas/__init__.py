"""Request and response bodies of the REST routes, one module per router (the OpenAPI names come from here)."""
