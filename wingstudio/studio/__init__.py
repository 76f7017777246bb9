"""The studio: a viser application that draws and edits one aircraft document.

The studio holds no physics and no XML. It draws what :mod:`wingstudio.model` and
:mod:`wingstudio.aero` return and changes the document only through its edit API.

Example::

    from wingstudio.studio.app import serve
    serve("sample_models/plane/plane.urdf", host="127.0.0.1", port=8080, allow_outside=False)
"""
