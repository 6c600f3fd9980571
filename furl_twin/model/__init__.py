"""furl_twin.model"""
