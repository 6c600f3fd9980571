"""furl_twin.ros"""
