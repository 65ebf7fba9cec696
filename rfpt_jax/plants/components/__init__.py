"""Parts shared by several plants and not registered as plants themselves (the DC drive of the
wheeled carts)."""
